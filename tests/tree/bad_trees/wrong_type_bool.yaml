# expect: wrong_type_bool.yaml:6:5: root/sequence: memory must be true or false, got 'yes please'
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    memory: yes please
    children:
      - wait: {ticks: 2}
