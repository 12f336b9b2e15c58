# expect: unknown_world.yaml:3:1: world: unknown world 'grsp'; worlds: grasp, pick_and_stow, shape_sorter, wheel_insertion, localise
fcbt_tree: 1
world: grsp
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
