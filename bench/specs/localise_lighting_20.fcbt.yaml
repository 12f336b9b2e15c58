fcbt_spec: 1
name: localisation over 20 seeds under changed lighting
tree: ../../tasks/localise.yaml
world: {variation: lighting, seeds: {start: 200, count: 20}}
expect:
  success_rate: 0.75
  final_alignment_mm: 0.5
