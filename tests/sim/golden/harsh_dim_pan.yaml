site: harsh_3.site.yaml
pose:
- 6.688473320783162
- 7.869975036360726
- -30.517537823974866
pan_deg: 25.0
lux: 45.0
frame_seed: 42
options: ip_camera
truth:
  pose:
    x_m: 6.688473
    y_m: 7.869975
    heading_deg: -30.517538
  pan_deg: 25.0
  lux: 45.0
  patterns:
  - route: red
    index: 11
    kind: destination
    world_xy_m:
    - 11.057114
    - 8.928132
    robot_xy_m:
    - 3.226135
    - 3.129979
    heading_deg: -76.916231
    visibility: partial
    circles:
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 11.00052
      - 9.171642
      robot_xy_m:
      - 3.053726
      - 3.311018
      centre_px:
      - -4.960359
      - 33.468306
      visibility: partial
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 11.057114
      - 8.928132
      robot_xy_m:
      - 3.226135
      - 3.129979
      centre_px:
      - 45.078419
      - 32.097932
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 11.113708
      - 8.684622
      robot_xy_m:
      - 3.398544
      - 2.94894
      centre_px:
      - 93.328231
      - 30.776551
      visibility: full
  - route: green
    index: 8
    kind: path
    world_xy_m:
    - 10.57562
    - 7.361033
    robot_xy_m:
    - 3.607117
    - 1.535461
    heading_deg: -113.229333
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 10.674223
      - 7.590766
      robot_xy_m:
      - 3.575402
      - 1.783441
      centre_px:
      - 298.683666
      - 36.619082
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 10.57562
      - 7.361033
      robot_xy_m:
      - 3.607117
      - 1.535461
      centre_px:
      - 346.247974
      - 38.091179
      visibility: full
  - route: green
    index: 9
    kind: path
    world_xy_m:
    - 9.861317
    - 6.043526
    robot_xy_m:
    - 3.660796
    - 0.037738
    heading_deg: -102.570255
    visibility: partial
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 9.915726
      - 6.287533
      robot_xy_m:
      - 3.583761
      - 0.275573
      centre_px:
      - 614.483725
      - 50.734803
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 9.861317
      - 6.043526
      robot_xy_m:
      - 3.660796
      - 0.037738
      centre_px:
      - 675.471285
      - 51.553933
      visibility: out
  - route: blue
    index: 4
    kind: path
    world_xy_m:
    - 7.4638
    - 7.412953
    robot_xy_m:
    - 0.9
    - 0.0
    heading_deg: -40.471098
    visibility: partial
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 7.273616
      - 7.575219
      robot_xy_m:
      - 0.653763
      - 0.043212
      centre_px:
      - 579.098449
      - 392.642459
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 7.4638
      - 7.412953
      robot_xy_m:
      - 0.9
      - 0.0
      centre_px:
      - 646.118949
      - 298.967509
      visibility: partial
  - route: blue
    index: 6
    kind: path
    world_xy_m:
    - 10.332234
    - 7.005191
    robot_xy_m:
    - 3.578143
    - 1.10532
    heading_deg: 39.622253
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 10.139667
      - 6.84576
      robot_xy_m:
      - 3.493211
      - 0.870189
      centre_px:
      - 472.474726
      - 46.464926
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 10.332234
      - 7.005191
      robot_xy_m:
      - 3.578143
      - 1.10532
      centre_px:
      - 427.843984
      - 42.415457
      visibility: full
  - route: blue
    index: 7
    kind: path
    world_xy_m:
    - 10.969285
    - 8.282786
    robot_xy_m:
    - 3.47818
    - 2.529431
    heading_deg: 80.843055
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 10.9295
      - 8.035972
      robot_xy_m:
      - 3.56924
      - 2.296605
      centre_px:
      - 211.756187
      - 32.800345
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 10.969285
      - 8.282786
      robot_xy_m:
      - 3.47818
      - 2.529431
      centre_px:
      - 165.406173
      - 32.528486
      visibility: full
