# expect: include_missing.yaml:6:17: root/sequence[0]/include: included file 'nowhere.yaml' not found
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - include: {file: nowhere.yaml}
