# expect: bad_axes.yaml:6:25: root/sequence[0]/servo: axes must be a non-empty list of x, y, z, roll, pitch, yaw; got ['x', 'yew']
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3, axes: [x, yew], object: cube_main}
