/* meshlift: command-line front end of the meshlift animated-mesh codec. This file
 * only dispatches to the commands (cmd_*.c). */
#include "cli_common.h"
#include "commands.h"
#include "meshlift.h"

#include <stdio.h>
#include <string.h>

static const char usage[] =
    "Usage: meshlift COMMAND [ARGS]\n"
    "\n"
    "Compression of animated triangle meshes (fixed connectivity, moving vertices).\n"
    "\n"
    "Commands:\n"
    "  encode IN -o OUT.mlf   compress an OBJ folder, a .pc2 (+ --topology), an .obj,\n"
    "                         or a glTF animation (.gltf, .glb)\n"
    "  decode IN.mlf -o OUT   decompress to a folder of OBJ frames, a .pc2, or .glb/.gltf\n"
    "  info IN.mlf            show the header, chunks and sizes of a stream\n"
    "  compare A B            KG error, RMSE and maximum error between two animations\n"
    "\n"
    "Options:\n"
    "  -h, --help             show this help ('meshlift COMMAND --help' for a command)\n"
    "  --version              show the library version\n"
    "\n"
    "Exit status: 0 success, 1 error, 2 usage error.\n";

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
} command;

static const command commands[] = {
    {"encode", cmd_encode},
    {"decode", cmd_decode},
    {"info", cmd_info},
    {"compare", cmd_compare},
};

static const command *find_command(const char *name)
{
    size_t i;
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(commands[i].name, name) == 0)
            return &commands[i];
    return NULL;
}

int main(int argc, char **argv)
{
    const command *cmd;
    const char *word;

    if (argc < 2) {
        fputs(usage, stderr);
        return CLI_EXIT_USAGE;
    }
    word = argv[1];
    if (strcmp(word, "-h") == 0 || strcmp(word, "--help") == 0) {
        fputs(usage, stdout);
        return CLI_EXIT_OK;
    }
    if (strcmp(word, "--version") == 0) {
        printf("meshlift %s\n", ml_version_string());
        return CLI_EXIT_OK;
    }
    if (strcmp(word, "help") == 0) {
        /* "meshlift help encode" is "meshlift encode --help". */
        static char help_flag[] = "--help";
        char *help_argv[1];
        help_argv[0] = help_flag;
        if (argc < 3) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        }
        cmd = find_command(argv[2]);
        if (!cmd)
            return cli_usage_error(NULL, "unknown command '%s'", argv[2]);
        return cmd->run(1, help_argv);
    }
    cmd = find_command(word);
    if (!cmd) {
        if (word[0] == '-')
            return cli_usage_error(NULL, "unknown option '%s'", word);
        return cli_usage_error(NULL, "unknown command '%s'", word);
    }
    return cmd->run(argc - 2, argv + 2);
}
