# The paper's static experiment: 10 tabletop scenes x 3 tries = 30 episodes
# (the paper: open-loop seed 60 %, with VFAS 84 %).
name: static
scenarios:
  - ../tabletop/scene_01.yaml
  - ../tabletop/scene_02.yaml
  - ../tabletop/scene_03.yaml
  - ../tabletop/scene_04.yaml
  - ../tabletop/scene_05.yaml
  - ../tabletop/scene_06.yaml
  - ../tabletop/scene_07.yaml
  - ../tabletop/scene_08.yaml
  - ../tabletop/scene_09.yaml
  - ../tabletop/scene_10.yaml
tries: 3
