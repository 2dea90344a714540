// SPDX-License-Identifier: BSD-3-Clause
#include "vendor_box_model.hpp"

#ifndef VENDOR_BOX_NO_ENTRY_POINT
PARMG_DEFINE_SENSOR_MODEL_PLUGIN("vendor_box", "Vendor example: a square occupied patch per detection, no free space",
                                 vendor::BoxModel)
#endif
