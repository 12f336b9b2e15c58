fcbt_tree: 1
name: pick_and_stow
world: pick_and_stow
description: >
  The paper's pick-and-stow task: grasp the block (as in grasp.yaml, grasping again after a miss), lift it,
  carry it to where the demo held it over the box, checking after the lift and the carry that the fingers
  still hold it (picking it again from the start view when it dropped), switch the focus to the box, servo
  onto the box's demo view, lower it and let go.
demo: {dataset: ../datasets/pick_and_stow, episode: 0}
defaults:
  servo: {gain: 0.8, max_steps: 40, lost_ticks: 5, axes: [x, y, z, yaw], copy_height: true, min_ncc: null}
  replay: {axes: [x, y, z, yaw]}
  search: {min_ncc: null}
root:
  sequence:
    # grasp the block (reusable subtree: servo along the views the camera sees it in, check the hold, grasp again
    # after a miss), lift it and carry it to where the demo held it over the box (in the robot base frame: the
    # box is placed independently of the block); picked again from the start view when it drops meanwhile
    - include:
        file: reactions/carry_checked.yaml
        # with the block turned far the wrist ends near its limit and the arm may stop a few millimetres short
        # of the grasp pose: arrival within 4 mm counts (the fingers still close around the 25 mm block); the block
        # looks the same turned by a quarter: a grasp after a miss turns the hand, where something may stand in
        # the way of the demo's fingers
        params: {object: cube_main, approach: 5, grasp: 13, held: 29, lifted: 33, carried: 41, descend_tolerance_mm: 4.0, second_turn_deg: 90, third_turn_deg: -90, first_search_back_off_mm: 0, first_search_ring: 0, second_search_ring: 6}
        name: pick the block and carry it over the box
    - sequence:
        name: stow it
        children:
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
          # the block meets the box's floor in the last millimetres when it sits lower in the fingers than in the
          # demo: lowering ends there too, where the arm stops moving (up to 5 mm short)
          - replay: {start: 41, stop: 44, blocked_within_mm: 5.0, name: lower}
          - gripper: {command: demo, frame: 44}
          - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
