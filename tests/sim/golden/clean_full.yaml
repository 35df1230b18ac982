site: clean_1.site.yaml
pose:
- 10.020611957732582
- 6.457021311853619
- -160.58494714260365
pan_deg: 0.0
lux: 1450.0
frame_seed: 42
options: ip_camera
truth:
  pose:
    x_m: 10.020612
    y_m: 6.457021
    heading_deg: -160.584947
  pan_deg: 0.0
  lux: 1450.0
  patterns:
  - route: black
    index: 0
    kind: home
    world_xy_m:
    - 9.17179
    - 6.157853
    robot_xy_m:
    - 0.9
    - 0.0
    heading_deg: -160.584947
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 9.407574
      - 6.240956
      robot_xy_m:
      - 0.65
      - 0.0
      centre_px:
      - 319.5
      - 370.92271
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 9.17179
      - 6.157853
      robot_xy_m:
      - 0.9
      - 0.0
      centre_px:
      - 319.5
      - 271.193983
      visibility: full
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 8.936006
      - 6.074751
      robot_xy_m:
      - 1.15
      - 0.0
      centre_px:
      - 319.5
      - 210.280208
      visibility: full
  - route: black
    index: 1
    kind: path
    world_xy_m:
    - 7.579758
    - 5.59674
    robot_xy_m:
    - 2.588021
    - -0.0
    heading_deg: -166.076555
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 7.822413
      - 5.656896
      robot_xy_m:
      - 2.339168
      - 0.023925
      centre_px:
      - 311.607529
      - 89.095144
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 7.579758
      - 5.59674
      robot_xy_m:
      - 2.588021
      - -0.0
      centre_px:
      - 319.5
      - 77.129362
      visibility: full
  - route: black
    index: 2
    kind: path
    world_xy_m:
    - 5.655115
    - 5.311441
    robot_xy_m:
    - 4.498056
    - -0.370693
    heading_deg: 161.3573
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 5.891997
      - 5.231524
      robot_xy_m:
      - 4.301209
      - -0.216579
      centre_px:
      - 359.344525
      - 31.188885
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 5.655115
      - 5.311441
      robot_xy_m:
      - 4.498056
      - -0.370693
      centre_px:
      - 384.799487
      - 28.086599
      visibility: full
  - route: black
    index: 3
    kind: path
    world_xy_m:
    - 4.920018
    - 6.065176
    robot_xy_m:
    - 4.940803
    - -1.32592
    heading_deg: 143.424909
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 5.120787
      - 5.916207
      robot_xy_m:
      - 4.80097
      - -1.118684
      centre_px:
      - 504.46799
      - 23.796107
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 4.920018
      - 6.065176
      robot_xy_m:
      - 4.940803
      - -1.32592
      centre_px:
      - 532.693082
      - 21.988263
      visibility: full
