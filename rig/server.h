#pragma once
// The rig server under the name the harness includes (see rig_server.h).
#include "rig/rig_server.h"
