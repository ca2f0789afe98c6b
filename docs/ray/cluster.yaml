# A Ray cluster for sparus-gym sweeps and evaluations: `ray up docs/ray/cluster.yaml`, then
# `ray attach docs/ray/cluster.yaml` and run `sparus-gym tune ... --address auto` on the head node
# (or `ray submit docs/ray/cluster.yaml` a script). Adapt provider, instance types and the repository URL.
cluster_name: sparus-gym
max_workers: 4
provider:
  type: aws
  region: eu-west-1
auth:
  ssh_user: ubuntu
available_node_types:
  head:
    resources: {}
    node_config: {InstanceType: c7i.2xlarge, ImageId: ami-0a1b2c3d4e5f67890}  # an Ubuntu 24.04 image
  cpu_worker:
    min_workers: 0
    max_workers: 4
    resources: {}
    node_config: {InstanceType: c7i.4xlarge, ImageId: ami-0a1b2c3d4e5f67890}
head_node_type: head
# Every node needs the same sparus-gym (the driver checks the workers' version before any work).
setup_commands:
  - sudo apt-get update && sudo apt-get install -y python3-venv git
  - test -d sparus-gym || git clone https://example.org/sparus-gym.git sparus-gym
  - cd sparus-gym && python3 -m venv .venv && .venv/bin/pip install -c constraints.txt -e ".[ray]"
  - echo 'export PATH=$HOME/sparus-gym/.venv/bin:$PATH' >> ~/.bashrc
head_start_ray_commands:
  - ray stop; ray start --head --port=6379 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ray stop; ray start --address=$RAY_HEAD_IP:6379
