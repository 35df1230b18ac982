site: harsh_3.site.yaml
pose:
- 5.959182422390939
- 6.597548094131598
- 51.4272415626387
pan_deg: 0.0
lux: 1150.0
frame_seed: 42
options: ip_camera
truth:
  pose:
    x_m: 5.959182
    y_m: 6.597548
    heading_deg: 51.427242
  pan_deg: 0.0
  lux: 1150.0
  patterns:
  - route: red
    index: 8
    kind: path
    world_xy_m:
    - 8.165132
    - 10.086858
    robot_xy_m:
    - 4.103429
    - 0.450964
    heading_deg: -6.820568
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 7.916901
      - 10.116548
      robot_xy_m:
      - 3.971867
      - 0.663547
      centre_px:
      - 187.635384
      - 37.044318
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 8.165132
      - 10.086858
      robot_xy_m:
      - 4.103429
      - 0.450964
      centre_px:
      - 232.663349
      - 34.596097
      visibility: full
  - route: red
    index: 9
    kind: path
    world_xy_m:
    - 9.962098
    - 10.475994
    robot_xy_m:
    - 5.528084
    - -0.711306
    heading_deg: -9.956529
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 9.715863
      - 10.519219
      robot_xy_m:
      - 5.408349
      - -0.491844
      centre_px:
      - 391.912499
      - 16.605944
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 9.962098
      - 10.475994
      robot_xy_m:
      - 5.528084
      - -0.711306
      centre_px:
      - 422.008802
      - 15.37052
      visibility: full
  - route: red
    index: 10
    kind: path
    world_xy_m:
    - 10.823051
    - 9.935252
    robot_xy_m:
    - 5.642134
    - -1.72157
    heading_deg: -54.524049
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 10.67796
      - 10.138841
      robot_xy_m:
      - 5.710839
      - -1.481196
      centre_px:
      - 526.28675
      - 13.582443
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 10.823051
      - 9.935252
      robot_xy_m:
      - 5.642134
      - -1.72157
      centre_px:
      - 562.703341
      - 14.241384
      visibility: full
  - route: green
    index: 2
    kind: path
    world_xy_m:
    - 6.52034
    - 7.301183
    robot_xy_m:
    - 0.9
    - 0.0
    heading_deg: 33.20629
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 6.311164
      - 7.16427
      robot_xy_m:
      - 0.662536
      - 0.078171
      centre_px:
      - 239.478653
      - 364.432548
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 6.52034
      - 7.301183
      robot_xy_m:
      - 0.9
      - 0.0
      centre_px:
      - 319.5
      - 271.193983
      visibility: full
  - route: green
    index: 3
    kind: path
    world_xy_m:
    - 7.440247
    - 8.454656
    robot_xy_m:
    - 2.375374
    - 0.0
    heading_deg: 51.309334
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 7.283968
      - 8.259523
      robot_xy_m:
      - 2.125375
      - 0.000514
      centre_px:
      - 319.314231
      - 101.479538
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 7.440247
      - 8.454656
      robot_xy_m:
      - 2.375374
      - 0.0
      centre_px:
      - 319.5
      - 87.206734
      visibility: full
  - route: green
    index: 4
    kind: path
    world_xy_m:
    - 8.705112
    - 10.027348
    robot_xy_m:
    - 4.393585
    - -0.008306
    heading_deg: 54.881998
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 8.561296
      - 9.822856
      robot_xy_m:
      - 4.144039
      - -0.023372
      centre_px:
      - 323.957667
      - 33.870796
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 8.705112
      - 10.027348
      robot_xy_m:
      - 4.393585
      - -0.008306
      centre_px:
      - 320.99699
      - 29.699463
      visibility: full
  - route: green
    index: 5
    kind: path
    world_xy_m:
    - 9.213578
    - 10.859454
    robot_xy_m:
    - 5.361173
    - 0.11299
    heading_deg: 30.233822
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 8.997584
      - 10.733572
      robot_xy_m:
      - 5.128081
      - 0.20337
      centre_px:
      - 287.964046
      - 19.717535
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 9.213578
      - 10.859454
      robot_xy_m:
      - 5.361173
      - 0.11299
      centre_px:
      - 302.72202
      - 17.107494
      visibility: full
  - route: green
    index: 6
    kind: path
    world_xy_m:
    - 10.17306
    - 10.891201
    robot_xy_m:
    - 5.984237
    - -0.617354
    heading_deg: -26.440964
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 9.949211
      - 11.00252
      robot_xy_m:
      - 5.931697
      - -0.372937
      centre_px:
      - 369.669485
      - 11.565331
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 10.17306
      - 10.891201
      robot_xy_m:
      - 5.984237
      - -0.617354
      centre_px:
      - 401.836589
      - 11.106917
      visibility: full
  - route: green
    index: 7
    kind: path
    world_xy_m:
    - 11.234097
    - 9.388366
    robot_xy_m:
    - 5.47086
    - -2.38392
    heading_deg: -81.385383
    visibility: partial
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 11.19665
      - 9.635546
      robot_xy_m:
      - 5.640761
      - -2.200525
      centre_px:
      - 630.438465
      - 14.254713
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 11.234097
      - 9.388366
      robot_xy_m:
      - 5.47086
      - -2.38392
      centre_px:
      - 666.562365
      - 15.954375
      visibility: out
  - route: blue
    index: 4
    kind: path
    world_xy_m:
    - 7.4638
    - 7.412953
    robot_xy_m:
    - 1.575638
    - -0.667924
    heading_deg: -40.471098
    visibility: partial
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 7.273616
      - 7.575219
      robot_xy_m:
      - 1.58392
      - -0.418061
      centre_px:
      - 518.018075
      - 146.627842
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 7.4638
      - 7.412953
      robot_xy_m:
      - 1.575638
      - -0.667924
      centre_px:
      - 638.202255
      - 147.540344
      visibility: partial
  - route: blue
    index: 8
    kind: path
    world_xy_m:
    - 10.773625
    - 9.642507
    robot_xy_m:
    - 5.382444
    - -1.865458
    heading_deg: 120.22353
    visibility: partial
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 10.899469
      - 9.42649
      robot_xy_m:
      - 5.292023
      - -2.098533
      centre_px:
      - 635.082515
      - 17.858409
      visibility: partial
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 10.773625
      - 9.642507
      robot_xy_m:
      - 5.382444
      - -1.865458
      centre_px:
      - 595.434402
      - 16.88029
      visibility: full
  - route: blue
    index: 9
    kind: path
    world_xy_m:
    - 8.60488
    - 11.32121
    robot_xy_m:
    - 5.342652
    - 0.876789
    heading_deg: 170.895294
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 8.85173
      - 11.28165
      robot_xy_m:
      - 5.465637
      - 0.659132
      centre_px:
      - 223.450986
      - 16.008263
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 8.60488
      - 11.32121
      robot_xy_m:
      - 5.342652
      - 0.876789
      centre_px:
      - 188.865037
      - 17.306754
      visibility: full
