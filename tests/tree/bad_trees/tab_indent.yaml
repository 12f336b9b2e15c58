# expect: tab_indent.yaml:5:1: invalid YAML: found character '\t' that cannot start any token
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
	sequence: []
