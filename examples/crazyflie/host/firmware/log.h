#pragma once
#define LOG_UINT8 1
#define LOG_UINT32 3
#define LOG_INT32 6
#define LOG_GROUP_START(NAME) static const void *const log_##NAME[] = {
#define LOG_ADD(TYPE, NAME, ADDRESS) (const void *)(ADDRESS),
#define LOG_GROUP_STOP(NAME) }; const void *const *log_group_##NAME = log_##NAME;
