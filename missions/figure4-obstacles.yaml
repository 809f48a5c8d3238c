# The three obstacles of the paper's Figure 4 (Debnath et al., Drones 2023, 7(11), 678),
# scaled to p = 10 m, for missions/figure4.plan. QuickNav's detour is the paper's:
# wp1 - O1(ap3) - O1(ap4) - wp2 - O2(ap2) - O3(ap3) - wp3.
#
#   quicknav-mav convert missions/figure4.plan --obstacles missions/figure4-obstacles.yaml \
#       -o out/figure4.plan --plot out/figure4.png
safe_margin_m: 10.0           # the paper's p: every obstacle is a 20 m safe square

obstacles:
  - id: O1
    lat: -35.3630447
    lon: 149.1661103
  - id: O2
    lat: -35.3623597
    lon: 149.1661102
  - id: O3
    lat: -35.3617287
    lon: 149.1659342
