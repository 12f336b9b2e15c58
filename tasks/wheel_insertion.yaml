fcbt_tree: 1
name: wheel_insertion
world: wheel_insertion
description: >
  The paper's wheel-insertion task: grasp the wheel by its rim (servo on the wheel, replay the
  approach, close), carry it towards the stand, switch the focus to the stand, servo onto its demo
  view, replay the demo's placing and pushing onto the peg, and let go.
demo: {dataset: ../datasets/wheel_insertion, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
root:
  sequence:
    - sequence:
        name: grasp the wheel
        children:
          - focus: {object: wheel_root}
          - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, name: align on the wheel (start view)}
          - replay: {start: 0, stop: 4, name: approach}
          - servo: {frame: 4, threshold_mm: 1.5, threshold_deg: 1.0, name: align on the wheel (approach view)}
          - replay: {start: 4, stop: 11, name: descend}
          - gripper: {command: demo, frame: 11}
          - wait_for_close: {timeout_ticks: 40}
    - sequence:
        name: put it on the peg
        children:
          - replay: {start: 11, stop: 36, name: lift and carry}
          - focus: {object: stand_root}
          - servo: {frame: 36, threshold_mm: 1.5, threshold_deg: 1.0, name: align over the stand}
          - replay: {start: 36, stop: 66, name: place and push}
          - gripper: {command: demo, frame: 66}
          - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
