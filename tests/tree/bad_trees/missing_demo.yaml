# expect: missing_demo.yaml:1:1: demo: missing 'demo: {dataset: PATH, episode: N}'
fcbt_tree: 1
root:
  wait: {ticks: 1}
