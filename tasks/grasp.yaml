fcbt_tree: 1
name: grasp
world: grasp
description: >
  Grasp the block and lift it. Servo coarsely onto the block as the demo saw it from the start pose
  (falling back to a nearer demo view if that alignment fails), replay the demo's approach, servo
  finely on the approach view (the block 0.22 m away, beyond the minimum range of wrist RGB-D
  cameras such as the SR300's 0.2 m), replay the descent, close as the demo did, wait for the
  fingers, lift. Both servos check colour: the block is one flat colour, and a fit that locks onto the
  table's grain maps it onto wood.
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
    - selector:
        name: coarse alignment, with a fallback
        children:
          - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, max_chroma_shift: 0.08, name: align (start view)}
          - sequence:
              name: re-align from a nearer view
              children:
                - replay: {start: 0, stop: 2, name: nearer}
                - servo: {frame: 2, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, name: align (nearer view)}
                - replay: {start: 2, stop: 0, name: back to the start view}
    - replay: {start: 0, stop: 4, name: approach}
    - servo: {frame: 4, threshold_mm: 1.5, threshold_deg: 1.0, max_chroma_shift: 0.08, name: align (approach view)}
    - replay: {start: 4, stop: 10, name: descend}
    - gripper: {command: demo, frame: 10}
    - wait_for_close: {timeout_ticks: 40}
    - replay: {start: 10, stop: 30, name: lift}
