/* Text forms of library enumerations, shared by the commands that accept or print
 * them, so "4,2" means the same filter everywhere. */
#ifndef ML_NAMES_H
#define ML_NAMES_H

#include "meshlift.h"

/* "2,0", "2,2", "4,2", "6,2"; NULL for a value this CLI does not know. */
const char *ml_filter_name(ml_filter filter);

/* Returns 0 and sets *filter for one of the names above, else -1. */
int ml_filter_parse(const char *text, ml_filter *filter);

/* The names accepted by ml_filter_parse, for messages: "2,0 2,2 4,2 6,2". */
const char *ml_filter_choices(void);

#endif
