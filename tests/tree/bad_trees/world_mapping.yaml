# expect: world_mapping.yaml:3:1: world must be a string, got {'name': 'grasp'}
fcbt_tree: 1
world:
  name: grasp
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
