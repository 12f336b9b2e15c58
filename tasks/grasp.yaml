fcbt_tree: 1
name: grasp
world: grasp
description: >
  Grasp the block and lift it. Replay the demo's first, object-independent move (from the fixed start
  pose down towards the table), servo onto the block as the demo saw it there, replay to the hover
  frame and servo again finely, replay the descent, close as the demo did, wait for the fingers, lift.
demo: {dataset: ../datasets/grasp, episode: 0}
defaults:
  # the simulated iiwa keeps its tool facing down: servo and replay x, y, z and yaw; the table height
  # is the demo's, so the height is copied from the demo rather than servoed; the block is one flat
  # colour, whose appearance correlation is mostly noise, so FrameAlign's appearance check is off
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
root:
  sequence:
    - focus: {object: cube_main}
    - replay: {start: 0, stop: 5, name: approach}
    - servo: {frame: 5, threshold_mm: 3.0, threshold_deg: 1.5, name: align (approach view)}
    - replay: {start: 5, stop: 7, name: to hover}
    - servo: {frame: 7, threshold_mm: 2.0, threshold_deg: 1.0, name: align (hover)}
    - replay: {start: 7, stop: 10, name: descend}
    - gripper: {command: demo, frame: 10}
    - wait_for_close: {timeout_ticks: 40}
    - replay: {start: 10, stop: 30, name: lift}
