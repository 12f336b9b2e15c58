# expect: missing_param.yaml:6:7: root/sequence[0]/servo: missing parameter 'frame' for servo
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {gain: 0.5}
