# A reusable subtree, included by the task trees: grasp the object in focus and check that the fingers hold it,
# up to three times (grasp_attempt.yaml: the approach along the demo's views, the blind descent, the close and
# the check; after a miss, back to the start view). The second and third grasps may turn the hand about the
# grasp's axis first (second_turn_deg, third_turn_deg), for an object that looks the same turned so: where
# something stands in the way of the demo's fingers, another side's grasp. 0: the demo's grasp again.
fcbt_tree: 1
params:
  start: 0              # the start view: the demo frame the first servo aligns to
  approach: null        # the last view the camera sees the object with depth from (beyond its minimum range)
  grasp: null           # the demo frame where the fingers close
  held: null            # a demo frame where the demo's fingers hold the object (after the close settled)
  second_turn_deg: 0    # the second grasp's turn about the grasp's axis (deg)
  third_turn_deg: 0     # the third grasp's
  chroma: 0.08          # the servos' colour check (max_chroma_shift)
  # each grasp's search where the object does not align from the start view (grasp_attempt's search_ring and
  # search_back_off_mm); by default the first grasp searches all round, the later ones turn and back off only.
  # Where a turned grasp follows, the first may look only around where it is (back-off 0, ring 0) and leave the
  # search all round to the second: an object partly hidden from the start view is then grasped turned sooner
  first_search_back_off_mm: 50.0
  first_search_ring: 6
  second_search_ring: 0
  third_search_ring: 0
  approach_mm: 1.5      # the approach servo's thresholds
  approach_deg: 1.0
  descend_tolerance_mm: 1.0
root:
  selector:
    name: grasp, again from the start view after a miss
    children:
      - include:
          file: grasp_attempt.yaml
          params: {start: "${start}", approach: "${approach}", grasp: "${grasp}", held: "${held}", search_back_off_mm: "${first_search_back_off_mm}", search_ring: "${first_search_ring}", chroma: "${chroma}", approach_mm: "${approach_mm}", approach_deg: "${approach_deg}", descend_tolerance_mm: "${descend_tolerance_mm}"}
          name: first grasp
      - include:
          file: grasp_attempt.yaml
          params: {start: "${start}", approach: "${approach}", grasp: "${grasp}", held: "${held}", turn_deg: "${second_turn_deg}", search_ring: "${second_search_ring}", chroma: "${chroma}", approach_mm: "${approach_mm}", approach_deg: "${approach_deg}", descend_tolerance_mm: "${descend_tolerance_mm}"}
          name: second grasp
      - include:
          file: grasp_attempt.yaml
          params: {start: "${start}", approach: "${approach}", grasp: "${grasp}", held: "${held}", turn_deg: "${third_turn_deg}", search_ring: "${third_search_ring}", chroma: "${chroma}", approach_mm: "${approach_mm}", approach_deg: "${approach_deg}", descend_tolerance_mm: "${descend_tolerance_mm}"}
          name: third grasp
