# expect: world_list.yaml:3:1: world must be a string, got ['grasp', 'localise']
fcbt_tree: 1
world: [grasp, localise]
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
