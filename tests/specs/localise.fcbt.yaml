fcbt_spec: 1
name: localisation under changed lighting ends on the reference view
tree: ../../tasks/localise.yaml
world: {variation: lighting, seeds: [5000]}
expect:
  outcome: success
  max_ticks: 60
  final_alignment_mm: 0.3
