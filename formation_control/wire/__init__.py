"""Wire formats of the suite's own data (numpy only: the bag tools read them without ROS).

Each format is a table of named, typed columns carried by a standard, stamped and framed
``sensor_msgs/PointCloud2`` (one point per row; ``cloud`` packs and checks the table). One
module per format: ``relative`` (range/bearing measurements of the other agents),
``bearings`` (the navigator's broadcast) and ``contacts`` (what touches what, per step).
"""
