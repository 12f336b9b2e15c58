# expect: gripper_demo_needs_frame.yaml:6:7: root/sequence[0]/gripper: command 'demo' needs the frame whose gripper state is copied
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - gripper: {command: demo}
