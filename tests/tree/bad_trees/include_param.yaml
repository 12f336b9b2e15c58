# expect: include_param.yaml:7:7: root/sequence[0]/include: align_sub.yaml needs param 'frame'
# expect: include_param.yaml:7:48: root/sequence[0]/include: align_sub.yaml has no param 'fram' (declared: frame, object)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - include: {file: align_sub.yaml, params: {fram: 3}}
