fcbt_tree: 1
name: grasp
world: grasp
description: >
  Grasp the block and lift it. Servo the wrist camera coarsely to the demo's first view of the block
  (seen from afar), replay the demo's approach to the hover frame, servo finely there (the block now
  fills more of the view), replay the descent, close as the demo did, wait for the fingers, lift.
demo: {dataset: ../datasets/grasp, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5}
root:
  sequence:
    - focus: {object: cube_main}
    - servo: {frame: 0, threshold_mm: 4.0, threshold_deg: 1.5, name: coarse align (far view)}
    - replay: {start: 0, stop: 7}
    - servo: {frame: 7, threshold_mm: 1.0, threshold_deg: 0.5, name: fine align (hover)}
    - replay: {start: 7, stop: 10}
    - gripper: {command: demo, frame: 10}
    - wait_for_close: {timeout_ticks: 40}
    - replay: {start: 10, stop: 29, name: lift}
