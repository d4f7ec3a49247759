/* The meshlift commands. Each takes the words after its name and returns the exit
 * status (CLI_EXIT_OK, CLI_EXIT_ERROR or CLI_EXIT_USAGE). */
#ifndef COMMANDS_H
#define COMMANDS_H

int cmd_encode(int argc, char **argv);
int cmd_decode(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_compare(int argc, char **argv);

#endif
