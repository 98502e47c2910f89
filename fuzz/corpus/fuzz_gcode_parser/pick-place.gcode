G21
G90
; pick and place: Thesis Fig. 7.11: three objects stacked at the centre, 3 objects
G28
; release (thesis commandType 3): start with the gripper open
M280 P0 S40
G4 S0.5
; object 1: pick at (34.641, 20, 10), place at (0, 0, 10)
G0 X34.641 Y20 Z50 F4800
G1 Z10 F1200
; grip (thesis commandType 2)
M280 P0 S100
G4 S0.5
G1 Z50
G0 X0 Y0 F4800
G1 Z10 F1200
; release (thesis commandType 3)
M280 P0 S40
G4 S0.5
G1 Z50
; object 2: pick at (-34.641, 20, 10), place at (0, 0, 30)
G0 X-34.641 Y20 F4800
G1 Z10 F1200
; grip (thesis commandType 2)
M280 P0 S100
G4 S0.5
G1 Z50
G0 X0 Y0 Z70 F4800
G1 Z30 F1200
; release (thesis commandType 3)
M280 P0 S40
G4 S0.5
G1 Z70
; object 3: pick at (0, -40, 10), place at (0, 0, 50)
G0 Y-40 Z50 F4800
G1 Z10 F1200
; grip (thesis commandType 2)
M280 P0 S100
G4 S0.5
G1 Z50
G0 Y0 Z90 F4800
G1 Z50 F1200
; release (thesis commandType 3)
M280 P0 S40
G4 S0.5
G1 Z90
