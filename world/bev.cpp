#include "world/bev.h"
