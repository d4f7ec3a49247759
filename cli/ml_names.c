/* Names of library enumerations (see ml_names.h). */
#include "ml_names.h"

#include <string.h>

static const struct {
    const char *name;
    ml_filter filter;
} filters[] = {
    {"2,0", ML_FILTER_2_0},
    {"2,2", ML_FILTER_2_2},
    {"4,2", ML_FILTER_4_2},
    {"6,2", ML_FILTER_6_2},
};

const char *ml_filter_name(ml_filter filter)
{
    size_t i;
    for (i = 0; i < sizeof filters / sizeof filters[0]; i++)
        if (filters[i].filter == filter)
            return filters[i].name;
    return NULL;
}

int ml_filter_parse(const char *text, ml_filter *filter)
{
    size_t i;
    for (i = 0; i < sizeof filters / sizeof filters[0]; i++)
        if (strcmp(filters[i].name, text) == 0) {
            *filter = filters[i].filter;
            return 0;
        }
    return -1;
}

const char *ml_filter_choices(void)
{
    return "2,0 2,2 4,2 6,2";
}
