// api: placeholder, replaced by the library entry points.
#pragma once
