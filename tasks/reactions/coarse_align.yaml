# A reusable subtree, included by grasp_attempt.yaml: the coarse alignment on the start view, without a
# search where it fails.
fcbt_tree: 1
params:
  start: 0            # the start view: the demo frame aligned to
  chroma: 0.08        # the servo's colour check (max_chroma_shift)
root:
  servo: {frame: "${start}", threshold_mm: 5.0, threshold_deg: 2.0, max_steps: 60, lost_ticks: 8, look_alikes: true, max_chroma_shift: "${chroma}", name: align (start view)}
