# expect: servo_unknown_object.yaml:6:25: root/sequence[0]/servo: object 'box' is not in the demo's masks (objects: cube_main)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 2, object: box}
