site: clean_1.site.yaml
pose:
- 5.718813498262986
- 5.650536736880275
- 152.5670561856149
pan_deg: 0.0
lux: 7.0
frame_seed: 42
options: ip_camera
truth:
  pose:
    x_m: 5.718813
    y_m: 5.650537
    heading_deg: 152.567056
  pan_deg: 0.0
  lux: 7.0
  patterns:
  - route: black
    index: 3
    kind: path
    world_xy_m:
    - 4.920018
    - 6.065176
    robot_xy_m:
    - 0.9
    - -0.0
    heading_deg: 143.424909
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 5.120787
      - 5.916207
      robot_xy_m:
      - 0.653176
      - 0.039721
      centre_px:
      - 278.355393
      - 369.258989
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 4.920018
      - 6.065176
      robot_xy_m:
      - 0.9
      - -0.0
      centre_px:
      - 319.5
      - 271.193983
      visibility: full
  - route: black
    index: 4
    kind: path
    world_xy_m:
    - 1.749793
    - 7.710778
    robot_xy_m:
    - 4.471881
    - -0.0
    heading_deg: 126.502032
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 1.898506
      - 7.509819
      robot_xy_m:
      - 4.247307
      - 0.109848
      centre_px:
      - 299.042459
      - 32.086977
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 1.749793
      - 7.710778
      robot_xy_m:
      - 4.471881
      - -0.0
      centre_px:
      - 319.5
      - 28.483831
      visibility: full
  - route: black
    index: 5
    kind: path
    world_xy_m:
    - 1.461423
    - 9.276285
    robot_xy_m:
    - 5.449069
    - -1.256612
    heading_deg: 74.475247
    visibility: full
    circles:
    - size: small
      diameter_m: 0.1
      world_xy_m:
      - 1.394509
      - 9.035407
      robot_xy_m:
      - 5.397483
      - -1.011992
      centre_px:
      - 468.78477
      - 16.720709
      visibility: full
    - size: large
      diameter_m: 0.2
      world_xy_m:
      - 1.461423
      - 9.276285
      robot_xy_m:
      - 5.449069
      - -1.256612
      centre_px:
      - 503.15748
      - 16.179854
      visibility: full
