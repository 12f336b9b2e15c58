fcbt_tree: 1
name: wheel_insertion
world: wheel_insertion
description: >
  The paper's wheel-insertion task: measure where the stand is from the start view (looking for it
  where it is partly out of that view, as a noisy camera cannot measure it there); grasp the wheel
  by its rim (pre-shape the fingers as the demo did, servo on the wheel from the start and finely on
  the approach view, 0.24 m away: nearer views are inside the minimum range of wrist RGB-D cameras
  such as the SR300's 0.2 m; replay the descent, close); lift it, carry it to where the demo
  held it over the stand (moved as the stand was), switch the focus to the stand, servo onto its
  demo view, lower the wheel onto the peg and let go. The demo's hold frames 41-67 are not
  replayed: there the demonstrator's TCP drifts 15 mm while the wheel settles, and commanding that
  drift jams the wheel on the peg.
demo: {dataset: ../datasets/wheel_insertion, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
root:
  sequence:
    - sequence:
        name: grasp the wheel
        children:
          # the stand is in view from the start: measure how it was moved from the demo's, for the carry
          - selector:
              name: measure the stand
              children:
                - measure: {frame: 0, object: stand_root, key: stand, name: measure the stand (start view)}
                # the stand is at the start view's edge: where it is partly out of view, look for it (back off
                # 5 cm, then around that view, towards where the demo saw it first), keep where it stands and
                # come back to the start view
                - search: {frame: 0, object: stand_root, key: stand, come_back: true, name: look for the stand}
          - focus: {object: wheel_root}
          - gripper: {command: demo_width, frame: 2, name: pre-shape the fingers as the demo did}
          - selector:
              name: align on the wheel, looking for it where it is out of view
              children:
                - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_chroma_shift: 0.08, name: align on the wheel (start view)}
                - sequence:
                    name: look for the wheel, then align on it
                    children:
                      - search: {frame: 0, object: wheel_root, min_ncc: null, max_chroma_shift: 0.08, name: look for the wheel}
                      - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_chroma_shift: 0.08, name: align on the wheel (where it was found)}
          - replay: {start: 0, stop: 4, name: approach}
          - servo: {frame: 4, threshold_mm: 1.0, threshold_deg: 0.5, max_chroma_shift: 0.08, name: align on the wheel (approach view)}
          - replay: {start: 4, stop: 11, name: descend}
          - gripper: {command: demo, frame: 11}
          - wait_for_close: {timeout_ticks: 40}
    - sequence:
        name: put it on the peg
        children:
          - replay: {start: 11, stop: 31, name: lift}
          # the stand is placed independently of the wheel: go where the demo held the wheel over the
          # stand (in the robot base frame), moved as the stand was measured to be, not by the demo's
          # motion from the grasp
          - replay: {start: 31, stop: 38, reference: base, relative_to: stand, name: carry to the stand}
          - focus: {object: stand_root}
          # the held wheel hides part of the stand and moves with the camera: the colour check rejects fits on it
          - selector:
              name: align over the stand, looking for it where it does not align
              children:
                - servo: {frame: 38, threshold_mm: 1.5, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, max_chroma_shift: 0.08, name: align over the stand}
                - sequence:
                    name: look for the stand, then align over it
                    children:
                      - search: {frame: 38, min_ncc: null, max_chroma_shift: 0.08, name: look for the stand over it}
                      - servo: {frame: 38, threshold_mm: 1.5, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, max_chroma_shift: 0.08, name: align over the stand (where it was found)}
          # the wheel meets the base plate in the last millimetres (the grasp holds it a little lower than
          # the demo's did), so arrival within 3 mm counts
          - replay: {start: 38, stop: 40, tolerance_mm: 3.0, name: lower onto the peg}
          - gripper: {command: demo, frame: 68}
          - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
