fcbt_tree: 1
name: grasp_any_colour
world: grasp
description: >
  grasp.yaml without its colour checks, for blocks of other colours than the demo's (the
  generalisation run): the same servos, replays and grasp, but an alignment is not rejected for
  mapping the block onto other colours, so a block tinted away from the demo's red is still
  followed (and a fit that locks onto the table is not caught).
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
          - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, name: align (start view)}
          - sequence:
              name: re-align from a nearer view
              children:
                - replay: {start: 0, stop: 2, name: nearer}
                - servo: {frame: 2, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, name: align (nearer view)}
                - replay: {start: 2, stop: 0, name: back to the start view}
    - replay: {start: 0, stop: 4, name: approach}
    - servo: {frame: 4, threshold_mm: 1.5, threshold_deg: 1.0, name: align (approach view)}
    - replay: {start: 4, stop: 10, name: descend}
    - gripper: {command: demo, frame: 10}
    - wait_for_close: {timeout_ticks: 40}
    - replay: {start: 10, stop: 30, name: lift}
