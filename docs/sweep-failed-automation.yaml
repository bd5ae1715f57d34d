# A Prefect automation: a notification whenever a knoxel sweep's flow run ends Failed, that is
# when fewer runs passed than its --min-pass (or the sweep itself broke). Replace BLOCK_ID with
# the id of a notification block (Slack, Microsoft Teams, e-mail, a custom webhook ...) made in
# the Prefect UI (Blocks) or in Python; `prefect block ls` lists the ids. Then:
#   prefect automation create --from-file sweep-failed-automation.yaml
name: knoxel sweep failed
description: a knoxel-sweep flow run ended Failed (pass rate below --min-pass)
enabled: true
trigger:
  type: event
  posture: Reactive
  expect: ["prefect.flow-run.Failed"]
  match_related:
    prefect.resource.role: flow
    prefect.resource.name: knoxel-sweep
  threshold: 1
  within: 0
actions:
  - type: send-notification
    block_document_id: BLOCK_ID
    subject: "knoxel sweep failed: {{ flow_run.name }}"
    body: |
      knoxel sweep {{ flow_run.name }} ended {{ flow_run.state.name }}: {{ flow_run.state.message }}
      data dir: {{ flow_run.parameters['data_dir'] }} (knoxel report --data {{ flow_run.parameters['data_dir'] }})
