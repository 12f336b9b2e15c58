fcbt_tree: 1
name: pick_and_stow
world: pick_and_stow
description: >
  The paper's pick-and-stow task: grasp the block (as in grasp.yaml), lift it, carry it to where the
  demo held it over the box, switch the focus to the box, servo onto the box's demo view, lower it and
  let go.
demo: {dataset: ../datasets/pick_and_stow, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
  search: {min_ncc: null}
root:
  sequence:
    - sequence:
        name: grasp the block
        children:
          - focus: {object: cube_main}
          - selector:
              name: coarse alignment, with fallbacks
              children:
                - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, max_chroma_shift: 0.08, name: align on the block (start view)}
                # the block turned far from the demo's, or at the view's edge: look again with the camera turned,
                # then backed off and around, and align from where it is found
                - sequence:
                    name: look for the block, then align on it
                    children:
                      - search: {frame: 0, turns_deg: [30, -30], max_chroma_shift: 0.08, name: look for the block}
                      - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, max_chroma_shift: 0.08, name: align on the block (where it was found)}
                - sequence:
                    name: re-align from a nearer view
                    children:
                      - replay: {start: 0, stop: 2, name: nearer}
                      - servo: {frame: 2, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, name: align on the block (nearer view)}
                      - replay: {start: 2, stop: 0, name: back to the start view}
          - replay: {start: 0, stop: 5, name: approach}
          - servo: {frame: 5, threshold_mm: 1.5, threshold_deg: 1.0, max_chroma_shift: 0.08, name: align on the block (approach view)}
          # with the block turned far the wrist ends near its limit and the arm may stop a few millimetres
          # short of the grasp pose: arrival within 4 mm counts (the fingers still close around the 25 mm block)
          - replay: {start: 5, stop: 13, tolerance_mm: 4.0, name: descend}
          - gripper: {command: demo, frame: 13}
          - wait_for_close: {timeout_ticks: 40}
    - sequence:
        name: stow it
        children:
          - replay: {start: 13, stop: 33, name: lift}
          # the box is placed independently of the block: carry the block to where the demo held it
          # over the box (in the robot base frame), not by the demo's motion from the grasp
          - replay: {start: 33, stop: 41, reference: base, name: carry over the box}
          - focus: {object: box_root}
          - selector:
              name: align over the box, looking for it where it is out of view
              children:
                - servo: {frame: 41, threshold_mm: 2.0, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, name: align over the box}
                - sequence:
                    name: look for the box, then align over it
                    children:
                      - search: {frame: 41, name: look for the box}
                      - servo: {frame: 41, threshold_mm: 2.0, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, name: align over the box (where it was found)}
          - replay: {start: 41, stop: 44, name: lower}
          - gripper: {command: demo, frame: 44}
          - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
