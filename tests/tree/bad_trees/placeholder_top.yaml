# expect: placeholder_top.yaml:5:11: root/servo: unknown placeholder ${frame} (declared params: none)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  servo: {frame: "${frame}", object: cube_main}
