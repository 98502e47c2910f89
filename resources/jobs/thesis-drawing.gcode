G21
G90
; drawing: Thesis Fig. 7.10: a square with both diagonals, 3 strokes
; pen-up travel 97.4 mm (in the given order 107.3 mm)
G28
; stroke 1
G0 X30 Y-30 Z20 F4800
G1 Z0 F600
G1 X-30 Y30 F1200
G0 Z20 F4800
; stroke 2
G0 Y-30
G1 Z0 F600
G1 X30 F1200
G1 Y30
G1 X-30
G1 Y-30
G1 X30 Y30
G0 Z20 F4800
