# A reusable subtree, included by the task trees: grasp the object in focus and check that the fingers hold it.
# The fingers open as the demo's were at the approach view; a coarse servo on the start view (looking for the
# object where it does not align); servos on the demo's views down to the approach view, the last one the camera
# sees the object with depth from, so that an object pushed meanwhile is followed; the descent replayed blind,
# the close copied from the demo. Among several objects of the object's colours, a servo's cold alignment sees
# only the one nearest the demo's placement (look_alikes). When a step fails (the object moved while the camera
# could not see it, the fingers closed on nothing), let go, back out along the descent, return to the start view
# and try again.
fcbt_tree: 1
params:
  start: 0            # the start view: the demo frame the first servo aligns to
  approach: null      # the last view the camera sees the object with depth from (beyond its minimum range)
  grasp: null         # the demo frame where the fingers close
  held: null          # a demo frame where the demo's fingers hold the object (after the close settled)
  nearer: 2           # a nearer view to align from where the start view does not align
  every: 2            # a servo on every that many demo frames between the start and the approach view
  attempts: 3         # grasps in all
  chroma: 0.08        # the servos' colour check (max_chroma_shift)
  approach_mm: 1.5    # the approach servo's thresholds
  approach_deg: 1.0
  descend_tolerance_mm: 1.0
root:
  retry:
    attempts: ${attempts}
    name: grasp, again from the start view after a miss
    child:
      selector:
        name: grasp, or let go and go back
        children:
          - sequence:
              name: grasp and check
              children:
                - gripper: {command: demo_width, frame: "${approach}", name: open the fingers as the demo did}
                - selector:
                    name: coarse alignment, with fallbacks
                    children:
                      - servo: {frame: "${start}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, max_chroma_shift: "${chroma}", name: align (start view)}
                      - sequence:
                          name: look for it, then align on it
                          children:
                            - search: {frame: "${start}", turns_deg: [30, -30], max_chroma_shift: "${chroma}", name: look for it}
                            - servo: {frame: "${start}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, max_chroma_shift: "${chroma}", name: align (where it was found)}
                      - sequence:
                          name: re-align from a nearer view
                          children:
                            - replay: {start: "${start}", stop: "${nearer}", name: nearer}
                            - servo: {frame: "${nearer}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, name: align (nearer view)}
                            - replay: {start: "${nearer}", stop: "${start}", name: back to the start view}
                # the camera sees the object with depth down to the approach view: servo on the demo's views on
                # the way, so that an object that moved meanwhile is followed
                - track:
                    start: ${start}
                    stop: ${approach}
                    between: servo
                    keyframes: computed
                    every: ${every}
                    slow_mm: null
                    servo: {threshold_mm: 5.0, threshold_deg: 2.0, max_chroma_shift: "${chroma}", look_alikes: true}
                    name: approach on the views the camera sees it in
                - servo: {frame: "${approach}", threshold_mm: "${approach_mm}", threshold_deg: "${approach_deg}", max_chroma_shift: "${chroma}", look_alikes: true, name: align (approach view)}
                - replay: {start: "${approach}", stop: "${grasp}", tolerance_mm: "${descend_tolerance_mm}", name: descend}
                - gripper: {command: demo, frame: "${grasp}"}
                - wait_for_close: {timeout_ticks: 40}
                - holding: {frame: "${held}", name: do the fingers hold it}
          - success_is_failure:
              name: then try again
              child:
                sequence:
                  name: let go and go back to the start view
                  children:
                    - gripper: {command: open, name: let go}
                    - wait_for_close: {timeout_ticks: 40, name: wait for the fingers to open}
                    - replay: {start: "${grasp}", stop: "${approach}", tolerance_mm: 3.0, max_steps: 80, name: back out along the descent}
                    - replay: {start: "${approach}", stop: "${start}", reference: base, tolerance_mm: 3.0, max_steps: 80, name: back to the start view}
