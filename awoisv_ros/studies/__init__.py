"""Model studies (ROS-free): the paper's model checks run on the v-beta-r model and the truth plant.

Entry point: `awoisv-model-study` (awoisv_ros.studies.cli:main).
"""
