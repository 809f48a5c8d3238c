# Obstacles on the legs of missions/example.plan (and example.waypoints), near ArduPilot's
# SITL home (-35.363261, 149.165230). Heights are metres above home; the mission flies at 10 m.
#
#   quicknav-mav convert missions/example.plan --obstacles missions/example-obstacles.yaml \
#       --clearance 2 -o out/example.plan --report out/example-report.json
#
# missions/obstacles-schema.yaml documents every key.
safe_margin_m: 1.0            # the paper's p: default half-size of a point's safe square, metres

obstacles:
  - id: mast-1                # a radio mast on the first leg (takeoff -> seq 3)
    lat: -35.362585
    lon: 149.165252
    half_size_m: 4.0          # safe square of 8 x 8 m around the mast
    height_m: 40

  - id: hangar                # a hangar on the camera leg (seq 3 -> seq 5); its footprint's
    polygon:                  # bounding box, grown by safe_margin_m, is the safe zone
      - [-35.3619991, 149.1662203]
      - [-35.3619991, 149.1664623]
      - [-35.3618008, 149.1664623]
      - [-35.3618008, 149.1662203]
    height_m: 12

  - id: shed                  # lower than the 10 m the mission flies at: the leg seq 5 -> 7
    lat: -35.362585           # passes over it and is left alone
    lon: 149.1674306
    half_size_m: 5.0
    height_m: 6

  - id: tree                  # a tree on the leg seq 7 -> seq 8
    circle: {lat: -35.3635674, lon: 149.1668805, radius_m: 8}
    height_m: 18

  - id: mast-2                # a mast on the approach (seq 8 -> seq 11, after DO_LAND_START)
    lat: -35.36391
    lon: 149.1655601
    half_size_m: 4.0
    height_m: 40
