# A reusable subtree, included by the task trees: grasp the object in focus (grasp_checked.yaml), lift it as the
# demo did and carry it to where the demo held it before the place (in the robot base frame, or moved as a
# measured placement was), checking after the lift and after the carry that the fingers still hold it. When it
# dropped, let go, return to the start view and grasp it again from there.
fcbt_tree: 1
params:
  object: null        # the object grasped and carried
  start: 0            # the start view
  approach: null      # the last view the camera sees the object with depth from
  grasp: null         # the demo frame where the fingers close
  held: null          # a demo frame where the demo's fingers hold the object
  lifted: null        # the demo frame where the lift ends
  carried: null       # the demo frame where the carry ends
  relative_to: ""     # a measure leaf's placement the carry's goal moves with ("": the demo's pose as it is)
  attempts: 3         # picks in all (each with grasp_checked's own attempts)
  second_turn_deg: 0  # grasp_checked's turns of the hand about the grasp's axis for its second and third grasp
  third_turn_deg: 0
  first_search_back_off_mm: 50.0  # grasp_checked's searches
  first_search_ring: 6
  second_search_ring: 0
  third_search_ring: 0
  chroma: 0.08
  approach_mm: 1.5
  approach_deg: 1.0
  descend_tolerance_mm: 1.0
root:
  retry:
    attempts: ${attempts}
    name: pick and carry, again from the start view after a drop
    child:
      selector:
        name: pick and carry, or go back
        children:
          - sequence:
              name: pick, lift and carry, checking the hold
              children:
                - focus: {object: "${object}"}
                - include:
                    file: grasp_checked.yaml
                    params: {start: "${start}", approach: "${approach}", grasp: "${grasp}", held: "${held}", second_turn_deg: "${second_turn_deg}", third_turn_deg: "${third_turn_deg}", first_search_back_off_mm: "${first_search_back_off_mm}", first_search_ring: "${first_search_ring}", second_search_ring: "${second_search_ring}", third_search_ring: "${third_search_ring}", chroma: "${chroma}", approach_mm: "${approach_mm}", approach_deg: "${approach_deg}", descend_tolerance_mm: "${descend_tolerance_mm}"}
                    name: grasp it
                - replay: {start: "${grasp}", stop: "${lifted}", name: lift}
                - holding: {frame: "${held}", name: still holding it after the lift}
                - replay: {start: "${lifted}", stop: "${carried}", reference: base, relative_to: "${relative_to}", name: carry}
                - holding: {frame: "${held}", name: still holding it after the carry}
          - success_is_failure:
              name: then pick it again
              child:
                sequence:
                  name: it dropped, go back to the start view
                  children:
                    - gripper: {command: open, name: open the fingers}
                    - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
                    - replay: {start: "${carried}", stop: "${start}", reference: base, tolerance_mm: 3.0, max_steps: 80, name: back to the start view}
