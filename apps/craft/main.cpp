#include "cli.h"

int main(int argc, char** argv) { return craft::cli::run(argc, argv); }
