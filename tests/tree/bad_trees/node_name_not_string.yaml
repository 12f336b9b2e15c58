# expect: node_name_not_string.yaml:7:24: root/sequence[0]/wait: name must be a string, got [1, 2]
# expect: node_name_not_string.yaml:8:24: root/sequence[1]/wait: name must be a string, got {'short': 'pause'}
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - wait: {ticks: 1, name: [1, 2]}
    - wait: {ticks: 1, name: {short: pause}}
