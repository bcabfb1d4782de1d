// The ROS 2 message definitions of the recorded types in the "ros2msg"
// schema encoding of MCAP's ros2 profile: the type's fields, then each
// type it uses after a line of 80 '=' and "MSG: pkg/Type". Field lists as
// in ros2/common_interfaces (the same as io/idl/ros2.idl).
#pragma once

namespace selene::io::schemas {

#define SELENE_MSG_SEP "================================================================================\n"

inline constexpr const char* kTime = "int32 sec\nuint32 nanosec\n";
inline constexpr const char* kVector3 = "float64 x\nfloat64 y\nfloat64 z\n";

inline constexpr const char* kTwist =
    "Vector3  linear\nVector3  angular\n" SELENE_MSG_SEP "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

#define SELENE_MSG_HEADER                                                                                   \
  SELENE_MSG_SEP "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n" SELENE_MSG_SEP \
                 "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"

inline constexpr const char* kTwistStamped =
    "std_msgs/Header header\nTwist twist\n" SELENE_MSG_HEADER SELENE_MSG_SEP
    "MSG: geometry_msgs/Twist\nVector3  linear\nVector3  angular\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

inline constexpr const char* kOdometry =
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
    "geometry_msgs/TwistWithCovariance twist\n" SELENE_MSG_HEADER SELENE_MSG_SEP
    "MSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Twist\nVector3  linear\nVector3  angular\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

inline constexpr const char* kImu =
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
    "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
    "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n" SELENE_MSG_HEADER
        SELENE_MSG_SEP "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

inline constexpr const char* kJointState =
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n" SELENE_MSG_HEADER;

inline constexpr const char* kBatteryState =
    "std_msgs/Header header\nfloat32 voltage\nfloat32 temperature\nfloat32 current\nfloat32 charge\n"
    "float32 capacity\nfloat32 design_capacity\nfloat32 percentage\nuint8 power_supply_status\n"
    "uint8 power_supply_health\nuint8 power_supply_technology\nbool present\nfloat32[] cell_voltage\n"
    "float32[] cell_temperature\nstring location\nstring serial_number\n" SELENE_MSG_HEADER;

inline constexpr const char* kLinkStatus =
    "std_msgs/Header header\nbool command_fresh\nfloat64 command_age_s\nuint64 commands_received\n"
    "uint64 commands_rejected\nuint64 telemetry_dropped\n" SELENE_MSG_HEADER;

inline constexpr const char* kCompressedImage =
    "std_msgs/Header header\nstring format\nuint8[] data\n" SELENE_MSG_HEADER;

inline constexpr const char* kCameraInfo =
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\n"
    "float64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n" SELENE_MSG_HEADER
        SELENE_MSG_SEP "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
    "uint32 width\nbool do_rectify\n";

inline constexpr const char* kClock =
    "builtin_interfaces/Time clock\n" SELENE_MSG_SEP "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

inline constexpr const char* kTFMessage =
    "geometry_msgs/TransformStamped[] transforms\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform\n"
    SELENE_MSG_HEADER SELENE_MSG_SEP
    "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n" SELENE_MSG_SEP
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

#define SELENE_MSG_NODE_ENTITIES                                                                              \
  SELENE_MSG_SEP "MSG: rmw_dds_common/NodeEntitiesInfo\nstring<=256 node_namespace\nstring<=256 node_name\n" \
                 "Gid[] reader_gid_seq\nGid[] writer_gid_seq\n"

// ros_discovery_info: the Gid of Humble (24 bytes) and of Iron on (16)
inline constexpr const char* kParticipantEntitiesInfoHumble =
    "Gid gid\nNodeEntitiesInfo[] node_entities_info_seq\n" SELENE_MSG_SEP "MSG: rmw_dds_common/Gid\nchar[24] data\n"
    SELENE_MSG_NODE_ENTITIES;
inline constexpr const char* kParticipantEntitiesInfoJazzy =
    "Gid gid\nNodeEntitiesInfo[] node_entities_info_seq\n" SELENE_MSG_SEP "MSG: rmw_dds_common/Gid\nchar[16] data\n"
    SELENE_MSG_NODE_ENTITIES;

#undef SELENE_MSG_NODE_ENTITIES
#undef SELENE_MSG_HEADER
#undef SELENE_MSG_SEP

}  // namespace selene::io::schemas
