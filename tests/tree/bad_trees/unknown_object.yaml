# expect: unknown_object.yaml:6:15: root/sequence[0]/focus: object 'cube_mian' is not in the demo's masks (objects: cube_main)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - focus: {object: cube_mian}
