# expect: align_sub.yaml:8:9: root/sequence[0]/include(align_sub.yaml)/sequence[1]/servo: frame 99 outside demo (0..30)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - include: {file: align_sub.yaml, params: {frame: 99}}
