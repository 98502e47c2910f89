; two colours: the job pauses for the pen change
G21 G90
G0 X0 Y0 Z250
M117 Drawing in black
G1 X20 F1200
G1 Y20
M0 (Put in the red pen)
M117 Drawing in red
G1 X0
G1 Y0
M1 (optional stop: look at it)
M117 Done
M30
(nothing after the end is sent)
G1 X50 Y50
