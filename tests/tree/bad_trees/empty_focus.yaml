# expect: empty_focus.yaml:7:15: root/sequence[0]/focus: object must not be empty
# expect: empty_focus.yaml:8:27: root/sequence[1]/measure: key must not be empty
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - focus: {object: ""}
    - measure: {frame: 3, key: "", object: cube_main}
