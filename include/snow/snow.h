/* libsnow: visual simulation of snow landscapes. The one header to include. */
#ifndef SNOW_SNOW_H
#define SNOW_SNOW_H

#include "snow/version.h"
#include "snow/export.h"
#include "snow/status.h"
#include "snow/param.h"
#include "snow/rng.h"
#include "snow/grid.h"
#include "snow/history.h"
#include "snow/scene.h"
#include "snow/surface.h"
#include "snow/mesh.h"
#include "snow/io.h"
#include "snow/progress.h"
#include "snow/accumulate.h"
#include "snow/fall.h"
#include "snow/melt.h"
#include "snow/render.h"
#include "snow/flake.h"
#include "snow/snowout.h"

#endif
