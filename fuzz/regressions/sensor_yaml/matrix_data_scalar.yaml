T_BS:
  cols: 4
  rows: 4
  data: pinhole
