<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for every process quad-ftc starts (FASTRTPS_DEFAULT_PROFILES_FILE).
     A reliable writer learns that its last samples arrived only when a reader answers a
     heartbeat; at the default period (3 s) a node's flush before exit waits up to that long.
     At 100 ms the graph's shutdown takes ~0.3 s instead of ~2 s; the loop's speed is the same
     (the readers acknowledge the other samples as they come). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="quad_ftc_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
