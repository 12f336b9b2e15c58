# expect: unknown_param.yaml:6:25: root/sequence[0]/servo: unknown parameter 'thresold_mm' for servo (did you mean 'threshold_mm'?)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3, thresold_mm: 2}
