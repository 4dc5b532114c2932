# A four-link arm traces a full circle between two posts. One criterion keeps clear of both:
# the sum of the two obstacle clearances plus a little manipulability (issue 13). With either
# clearance alone the arm hits the other post (tests/redundancy/test_sum_criterion.py).
name: two_posts_circle
mechanism:
  links: [1.0, 1.0, 1.0, 1.0]
obstacles:
  - {name: low, center: [1.5, -1.1], radius: 0.3}
  - {name: high, center: [1.5, 1.1], radius: 0.3}
path:
  start: [3.1, 0.0]
  segments:
    - {arc: {center: [2.6, 0.0], angle: "360 deg"}, duration: 4.0}
initial:
  auto: true
redundancy:
  constraints:
    avoid:
      optimal:
        goal: maximize
        criterion:
          sum:
            - {weight: 1.0, obstacle_clearance: {obstacle: low}}
            - {weight: 1.0, obstacle_clearance: {obstacle: high}}
            - {weight: 0.1, manipulability: {}}
settings:
  rate: 200
  on_singularity: continue
