# The paper's five stages (Section IV, Figs 6-7), from the launch pad and back to it.
# Heights are metres above the water surface; negative is a depth. Home is the pad's centre.
mission:
  - takeoff: {alt: 1.0}                        # off the pad
  - waypoint: {north: 4, east: 0, alt: 1.0}    # out over open water
  - waypoint: {north: 4, east: 0, alt: -1.35}  # stage 1: down through the surface, with the cut
  - loiter: {seconds: 2}                       # hold the paper's 1.35 m
  - waypoint: {north: 10, east: 0, alt: -1.35} # stages 2-4: rotate to 70 deg, cruise, rotate back
  - waypoint: {north: 10, east: 0, alt: 1.5}   # stage 5: up through the surface, and climb
  - rtl: {}                                    # home, and land on the pad
