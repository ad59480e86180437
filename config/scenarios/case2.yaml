# Case 2 of the paper (Sec. 5.3): the case 1 path at 5 m/s, all five controllers.
extends: case1
name: case2
description: >
  The case 1 path (same segments) at a constant 5 m/s, for comparing C-MPC, NMPC, LTVMPC,
  T-LTVMPC and FT-LTVMPC.
speed: 5.0
speed_sweep: [5.0]
controllers: [C-MPC, NMPC, LTVMPC, T-LTVMPC, FT-LTVMPC]
