#pragma once
// The rig client under the name the harness includes (see rig_client.h).
#include "rig/rig_client.h"
