# The paper's static experiment, in the twin: 10 tabletop scenes x 2 methods x 3 tries = 60
# episodes of `vfas run` (the paper, 8 objects x 15 tries on the real Panda: the open-loop seed
# planner 60 %, with VFAS 84 %). docs/campaigns.md: `vfas campaign scenarios/campaigns/static.yaml --out out/static`.
name: static
command: run
timeout_s: 1800                  # wall-clock limit of one episode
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
vary:
  method: [open_loop, vfas]      # the seed executed blind, or tracked and refined by VFAS
tries: 3
report:
  title: "Static tabletop grasping: open-loop seed vs VFAS"
  rows: [scenario, object]
  columns: [method]
  paper_label: "paper (real Panda)"
  paper:                         # overall rates: the columns' "all" rows
    - {method: open_loop, success_rate: 0.60}
    - {method: vfas, success_rate: 0.84}
videos: {best: 2, worst: 2}
