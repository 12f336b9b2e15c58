# expect: tag_python.yaml:5:9: YAML tag !!python/object/apply:os.system is not supported
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  wait: !!python/object/apply:os.system {args: [touch pwned]}
