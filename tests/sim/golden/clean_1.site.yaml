schema: floorpilot.site/1
size_m:
- 12.0
- 12.0
floor: clean
seed: 1440510675
geometry:
  large_diameter_m: 0.2
  small_diameter_m: 0.1
  spacing_m: 0.25
  colours:
    black:
      ink_rgb:
      - 25
      - 25
      - 28
      segment_by: value
      hue_deg: 0.0
      hue_band_deg: 20.0
      s_min: 0
      v_max: 80
    red:
      ink_rgb:
      - 205
      - 35
      - 40
      segment_by: hue
      hue_deg: 358.0
      hue_band_deg: 20.0
      s_min: 90
      v_max: 80
    green:
      ink_rgb:
      - 35
      - 150
      - 70
      segment_by: hue
      hue_deg: 138.0
      hue_band_deg: 20.0
      s_min: 90
      v_max: 80
    blue:
      ink_rgb:
      - 35
      - 70
      - 190
      segment_by: hue
      hue_deg: 226.0
      hue_band_deg: 20.0
      s_min: 90
      v_max: 80
routes:
- colour: black
  patterns:
  - kind: home
    pose:
    - 9.171790134285885
    - 6.157853278734063
    - -160.58494714260365
  - kind: path
    pose:
    - 7.579758181400655
    - 5.5967401512767925
    - -166.07655481740377
  - kind: path
    pose:
    - 5.655114768370828
    - 5.311440663252797
    - 161.35730015142627
  - kind: path
    pose:
    - 4.920017927996047
    - 6.065175901602946
    - 143.4249094903356
  - kind: path
    pose:
    - 1.7497927912344786
    - 7.710777794776135
    - 126.50203238505519
  - kind: path
    pose:
    - 1.461423026313732
    - 9.276285244476119
    - 74.4752470665358
  - kind: path
    pose:
    - 2.851519299333627
    - 10.848248637593318
    - 26.352189509916606
  - kind: path
    pose:
    - 6.102806082024746
    - 11.086488677524894
    - -10.83452574853112
  - kind: path
    pose:
    - 8.165131818989346
    - 10.086858196470297
    - -6.820568098070315
  - kind: path
    pose:
    - 9.96209805848089
    - 10.475993567756763
    - -9.956528773332515
  - kind: path
    pose:
    - 10.823050518883372
    - 9.935251612206303
    - -54.524048767294104
  - kind: destination
    pose:
    - 11.057113825392225
    - 8.928132143841253
    - -76.91623121574447
clutter: []
