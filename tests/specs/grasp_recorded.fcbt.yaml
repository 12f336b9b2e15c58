fcbt_spec: 1
name: a recorded grasp run (fcbt run --log) still meets its expectations
run_log: grasp_seed0_run.jsonl
expect:
  outcome: success
  max_ticks: 60
  leaves_ran: [align (start view), align (approach view), lift]
