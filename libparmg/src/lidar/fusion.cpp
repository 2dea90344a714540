// SPDX-License-Identifier: BSD-3-Clause
// Radar maps fused into LiDAR sweeps (parmg fuse, docs/lidar.md).
