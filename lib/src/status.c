#include "meshlift.h"

#define ML_STR2(x) #x
#define ML_STR(x) ML_STR2(x)

unsigned ml_version(void) { return ML_VERSION_NUMBER; }

const char *ml_version_string(void)
{
    return ML_STR(ML_VERSION_MAJOR) "." ML_STR(ML_VERSION_MINOR) "." ML_STR(ML_VERSION_PATCH);
}

const char *ml_status_string(ml_status s)
{
    switch (s) {
    case ML_OK: return "ok";
    case ML_NEED_INPUT: return "more input is needed";
    case ML_END: return "end of stream";
    case ML_ERR_INVALID_ARGUMENT: return "invalid argument";
    case ML_ERR_OUT_OF_MEMORY: return "out of memory";
    case ML_ERR_WRITE: return "the write callback failed";
    case ML_ERR_STATE: return "call not allowed in this state";
    case ML_ERR_BAD_SIGNATURE: return "not a meshlift stream (bad signature)";
    case ML_ERR_BAD_CRC: return "chunk CRC mismatch (damaged data)";
    case ML_ERR_UNSUPPORTED: return "unsupported stream feature (unknown critical chunk, newer version or method)";
    case ML_ERR_CORRUPT: return "corrupt stream (a field violates the specification)";
    case ML_ERR_TRUNCATED: return "truncated stream (input ended inside a chunk or before the end chunk)";
    case ML_ERR_LIMIT: return "stream exceeds a decoder limit";
    case ML_ERR_RANGE: return "coordinate not finite or too far outside the grid";
    case ML_ERR_TRAILING_DATA: return "data after the end chunk";
    case ML_ERR_ABORTED: return "stopped by the application chunk callback";
    case ML_ERR_NEED_MESH: return "the stream's connectivity is another stream's: its mesh is needed (not given, or another)";
    }
    return "unknown status";
}
