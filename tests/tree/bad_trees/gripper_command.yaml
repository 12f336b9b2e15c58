# expect: gripper_command.yaml:6:17: root/sequence[0]/gripper: command must be 'demo' or 'demo_width' or 'open' or 'close', got 'squeeze'
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - gripper: {command: squeeze}
