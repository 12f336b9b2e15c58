# expect: date_value.yaml:3:7: 2024-05-01 reads as a date; quote it to make it a string
fcbt_tree: 1
name: 2024-05-01
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
