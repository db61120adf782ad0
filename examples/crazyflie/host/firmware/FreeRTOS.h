#pragma once
#include <stdint.h>
typedef void *SemaphoreHandle_t;
typedef uint32_t TickType_t;
typedef long BaseType_t;
typedef unsigned long UBaseType_t;
typedef void *TaskHandle_t;
#define portMAX_DELAY ((TickType_t)0xffffffffUL)
