# expect: unknown_top_key.yaml:4:1: unknown top-level key 'rooot' (did you mean 'root'?)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
rooot:
  wait: {ticks: 1}
