fcbt_tree: 1
name: pick_and_stow
world: pick_and_stow
description: >
  The paper's pick-and-stow task: grasp the block (as in grasp.yaml), carry it over the box as the
  demo did, switch the focus to the box, servo onto the box's demo view, lower it and let go.
demo: {dataset: ../datasets/pick_and_stow, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
root:
  sequence:
    - sequence:
        name: grasp the block
        children:
          - focus: {object: cube_main}
          - selector:
              name: coarse alignment, with a fallback
              children:
                - servo: {frame: 0, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, name: align on the block (start view)}
                - sequence:
                    name: re-align from a nearer view
                    children:
                      - replay: {start: 0, stop: 2, name: nearer}
                      - servo: {frame: 2, threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, name: align on the block (nearer view)}
                      - replay: {start: 2, stop: 0, name: back to the start view}
          - replay: {start: 0, stop: 5, name: approach}
          - servo: {frame: 5, threshold_mm: 1.5, threshold_deg: 1.0, max_chroma_shift: 0.08, name: align on the block (approach view)}
          - replay: {start: 5, stop: 12, name: descend}
          - gripper: {command: demo, frame: 12}
          - wait_for_close: {timeout_ticks: 40}
    - sequence:
        name: stow it
        children:
          - replay: {start: 12, stop: 38, name: lift and carry}
          - focus: {object: box_root}
          - servo: {frame: 38, threshold_mm: 2.0, threshold_deg: 1.0, lost_ticks: 8, max_steps: 60, name: align over the box}
          - replay: {start: 38, stop: 41, name: lower}
          - gripper: {command: demo, frame: 41}
          - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
