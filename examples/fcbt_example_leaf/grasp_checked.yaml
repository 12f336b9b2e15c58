fcbt_tree: 1
name: grasp, depth checked
world: grasp
description: >
  The shipped grasp tree (tasks/grasp.yaml) with a check_depth guard from the fcbt-example-leaf
  plugin: after the fine servo, the wrist camera must measure depth over at least 90 % of the block
  within a RealSense D405's working range (7 cm to 50 cm) before the arm descends. With the
  renderer's perfect depth the guard passes; through a camera's sensor model (fcbt run --sensor)
  or on a real sensor it stops the grasp before a descent into a view FrameAlign could not align.
demo: {dataset: ../../datasets/grasp, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
  check_depth: {min_depth_m: 0.07, max_depth_m: 0.5}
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
    - replay: {start: 0, stop: 5, name: approach}
    - servo: {frame: 5, threshold_mm: 1.5, threshold_deg: 1.0, max_chroma_shift: 0.08, name: align (approach view)}
    - check_depth: {frame: 5, object: cube_main, min_valid: 0.9}
    - replay: {start: 5, stop: 10, name: descend}
    - gripper: {command: demo, frame: 10}
    - wait_for_close: {timeout_ticks: 40}
    - replay: {start: 10, stop: 30, name: lift}
